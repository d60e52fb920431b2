#!/usr/bin/env bash
# Install the system tools gaitcore needs when they are missing: Icarus Verilog (and the
# OSMesa library for offscreen MuJoCo rendering). apt is used only when we are root.
# ccache is wanted, not needed: Verilator's builds run under it when it is there (a
# rebuilt runtime and a core built before come from its cache; see
# cosim/verify/simulators.py), so it is installed along when we are root and skipped
# otherwise.
set -euo pipefail
need=()
command -v iverilog >/dev/null 2>&1 || need+=(iverilog)
[ -e /usr/lib/x86_64-linux-gnu/libOSMesa.so.8 ] || [ -e /usr/lib/aarch64-linux-gnu/libOSMesa.so.8 ] \
  || ldconfig -p 2>/dev/null | grep -q libOSMesa || need+=(libosmesa6)
want=()
command -v ccache >/dev/null 2>&1 || want+=(ccache)
if [ ${#need[@]} -eq 0 ]; then
  if [ ${#want[@]} -gt 0 ] && [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "gaitcore: installing ${want[*]} with apt-get (faster Verilator builds)"
    export DEBIAN_FRONTEND=noninteractive
    { apt-get update -qq && apt-get install -y -qq "${want[@]}" >/dev/null; } \
      || echo "gaitcore: could not install ${want[*]}; Verilator builds run without it" >&2
  fi
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "gaitcore: missing system packages: ${need[*]}." >&2
  echo "Install them (Debian/Ubuntu: sudo apt-get install -y ${need[*]}) and run again." >&2
  exit 1
fi
need+=("${want[@]}")
echo "gaitcore: installing ${need[*]} with apt-get"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq "${need[@]}" >/dev/null
