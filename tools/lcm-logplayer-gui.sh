#!/usr/bin/env bash
# Starts LCM's log player window on a recorded log (e.g. a run's
# out/run-*/memtirl.lcmlog) with memtirl's types on the class path. Debian's
# /usr/bin/lcm-logplayer-gui passes a JVM flag that JDK 17 rejects, so this
# runs the LogPlayer class directly (tools/lcm-gui-common.sh).
#   tools/lcm-logplayer-gui.sh [--lcm-url URL] [--build DIR] [--paused] LOGFILE
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
url="${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}"
build="$here/build"
paused=()
log=""
usage() {
  cat <<USAGE
usage: $0 [--lcm-url URL] [--build DIR] [--paused] LOGFILE
  --lcm-url URL  where to play the log (default: \$LCM_DEFAULT_URL or
                 udpm://239.255.76.67:7667?ttl=0; keep ttl=0)
  --build DIR    build folder holding share/java/memtirl_lcmtypes.jar (default: build/)
  --paused       open the log paused
Watch the replay with tools/lcm-spy.sh on the same URL. memtirl's own
processes refuse replayed messages (their signatures are spent, docs/security.md);
only processes started with --no-auth take them in.
Exit codes: 0 the player closed normally; 64 bad option or no LOGFILE; 66 LOGFILE
cannot be read; 69 no display, or the types jar or Java is missing; otherwise
the player's own. The meanings are the project's one table (README.md, "Exit codes").
USAGE
}
while [ $# -gt 0 ]; do
  case "$1" in
    --lcm-url) [ $# -ge 2 ] || { echo "lcm-logplayer-gui.sh: --lcm-url needs a value" >&2; exit 64; }
               url="$2"; shift 2 ;;
    --lcm-url=*) url="${1#*=}"; shift ;;
    --build) [ $# -ge 2 ] || { echo "lcm-logplayer-gui.sh: --build needs a value" >&2; exit 64; }
             build="$2"; shift 2 ;;
    --build=*) build="${1#*=}"; shift ;;
    --paused) paused=(--paused); shift ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "lcm-logplayer-gui.sh: unknown option '$1'" >&2; usage >&2; exit 64 ;;
    *) [ -z "$log" ] || { echo "lcm-logplayer-gui.sh: one LOGFILE only" >&2; exit 64; }
       log="$1"; shift ;;
  esac
done
[ -n "$log" ] || { echo "lcm-logplayer-gui.sh: no LOGFILE given" >&2; usage >&2; exit 64; }
[ -f "$log" ] && [ -r "$log" ] || { echo "lcm-logplayer-gui.sh: cannot read '$log'" >&2; exit 66; }
# shellcheck source=tools/lcm-gui-common.sh
. "$here/tools/lcm-gui-common.sh"
cp="$(lcm_gui_classpath lcm-logplayer-gui.sh "$build")"
lcm_gui_need_display lcm-logplayer-gui.sh
exec java -cp "$cp" lcm.logging.LogPlayer --lcm-url="$url" "${paused[@]}" "$log"
