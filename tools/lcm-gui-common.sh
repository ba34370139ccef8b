# Shared by tools/lcm-spy.sh and tools/lcm-logplayer-gui.sh (sourced, not run):
# the Java class path with memtirl's types and the display check. Debian's
# /usr/bin wrappers of these LCM tools pass JVM flags (-Xincgc) that JDK 17
# rejects, so the wrappers run the Java classes directly.

# lcm_gui_classpath PROG BUILD: prints the class path, or exits 69.
lcm_gui_classpath() {
  local prog="$1" jar="$2/share/java/memtirl_lcmtypes.jar"
  [ -f "$jar" ] || { echo "$prog: $jar not found: build the project first (cmake --build build)" >&2; exit 69; }
  command -v java >/dev/null || { echo "$prog: java not found: apt-get install default-jdk-headless" >&2; exit 69; }
  printf '%s' "/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$jar"
}

# lcm_gui_need_display PROG: these tools are windows; without a display Java
# would only print a HeadlessException stack trace. Exits 69 in one line.
lcm_gui_need_display() {
  local prog="$1" n
  if [ -z "${DISPLAY:-}" ]; then
    echo "$prog: no display (DISPLAY is not set): it opens a window; use ssh -X, or run it under xvfb-run -a, or read the system with build/bin/memtirl status" >&2
    exit 69
  fi
  # A local display (":N" or ":N.M") must have its X server's socket.
  if [[ "$DISPLAY" =~ ^:([0-9]+)([.][0-9]+)?$ ]]; then
    n="${BASH_REMATCH[1]}"
    if [ ! -S "/tmp/.X11-unix/X$n" ]; then
      echo "$prog: no X server on display $DISPLAY (no /tmp/.X11-unix/X$n): start one, or use xvfb-run -a" >&2
      exit 69
    fi
  fi
}
