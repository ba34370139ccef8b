#!/usr/bin/env bash
# Starts lcm-spy with memtirl's message types so that every channel decodes.
# Debian's /usr/bin/lcm-spy passes a JVM flag that JDK 17 rejects, so this
# runs the Spy class directly (tools/lcm-gui-common.sh).
#   tools/lcm-spy.sh [--lcm-url URL] [--build DIR]
# Default URL: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
url="${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}"
build="$here/build"
usage() {
  cat <<USAGE
usage: $0 [--lcm-url URL] [--build DIR]
  --lcm-url URL  LCM provider URL to watch (default: \$LCM_DEFAULT_URL or
                 udpm://239.255.76.67:7667?ttl=0)
  --build DIR    build folder holding share/java/memtirl_lcmtypes.jar (default: build/)
Exit codes: 0 lcm-spy closed normally; 64 bad option; 69 no display, or the
types jar or Java is missing; otherwise lcm-spy's own. The meanings are the project's one table
(README.md, "Exit codes").
USAGE
}
while [ $# -gt 0 ]; do
  case "$1" in
    --lcm-url) url="$2"; shift 2 ;;
    --lcm-url=*) url="${1#*=}"; shift ;;
    --build) build="$2"; shift 2 ;;
    --build=*) build="${1#*=}"; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "lcm-spy.sh: unknown option '$1'" >&2; usage >&2; exit 64 ;;
  esac
done
# shellcheck source=tools/lcm-gui-common.sh
. "$here/tools/lcm-gui-common.sh"
cp="$(lcm_gui_classpath lcm-spy.sh "$build")"
lcm_gui_need_display lcm-spy.sh
exec java -cp "$cp" lcm.spy.Spy --lcm-url="$url"
