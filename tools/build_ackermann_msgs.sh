#!/usr/bin/env bash
# Build and install the ackermann_msgs interface package for ROS 2 Jazzy.
#
# Why this exists: no package registry we can reach serves ackermann_msgs for
# the PyPI-wheel ROS 2 Jazzy (ros-jazzy-*). We therefore run the normal rosidl
# code generators (also from PyPI) over the two .msg files kept in
# tools/ackermann_msgs/ and install the result into a prefix of our own.
#
# Usage:   tools/build_ackermann_msgs.sh PREFIX
# Needs:   an activated venv (VIRTUAL_ENV set) holding
#            pip install "ros-jazzy-rclpy[fastrtps]" ros-jazzy-common-interfaces
#            pip install -r tools/requirements-ackermann.txt
#          plus cmake (>= 3.21), make, a C and C++ compiler (Debian: cmake,
#          build-essential) and the Python headers of the venv's interpreter
#          (a venv on Debian's /usr/bin/python3 needs the python3-dev package).
# Result:  PREFIX/env.sh -- source it (from sh or bash) and
#            python -c 'from ackermann_msgs.msg import AckermannDriveStamped'
#          works, including publishing/receiving through rclpy.
# Knobs:   ACK_KEEP_BUILD=1  keep the temporary build directory (path printed).
#
# Running it again with the same PREFIX replaces the earlier install.
set -euo pipefail

die() { echo "build_ackermann_msgs: error: $*" >&2; exit 1; }
note() { echo "build_ackermann_msgs: $*"; }

[ "$#" -eq 1 ] || die "usage: $0 PREFIX"
[ -n "${VIRTUAL_ENV:-}" ] || die "activate the venv that holds rclpy first (VIRTUAL_ENV is unset)"

# Absolute paths everywhere: cmake bakes them into generated files, and the
# env.sh we write must work from any working directory.
mkdir -p "$1"
PREFIX=$(cd "$1" && pwd -P)
VENV=$(cd "$VIRTUAL_ENV" && pwd -P)
HERE=$(cd "$(dirname "$0")" && pwd -P)
SRC="$HERE/ackermann_msgs"
PY="$VENV/bin/python3"

[ -f "$SRC/CMakeLists.txt" ] && [ -f "$SRC/package.xml" ] || die "missing package sources in $SRC"
[ -x "$PY" ] || die "no python3 in $VENV/bin"
[ "$PREFIX" != "$VENV" ] || die "PREFIX must not be the venv itself (we would mix our files into pip's)"

# ---------------------------------------------------------------- preflight
# Fail early with a clear hint instead of deep inside cmake.
for tool in cmake make cc c++; do
  command -v "$tool" >/dev/null 2>&1 || die "'$tool' not found (Debian: apt-get update && apt-get install -y cmake build-essential)"
done
# cmake_language(DEFER) needs 3.19 and the IMPORTED_TARGETS directory
# property 3.21; both are used by the path fixer below.
cmake_ver=$(cmake --version | sed -n 's/^cmake version \([0-9]*\.[0-9]*\).*/\1/p')
case "$cmake_ver" in
  3.2[1-9]|3.[3-9][0-9]|[4-9].*) ;;
  *) die "cmake >= 3.21 needed, found ${cmake_ver:-unknown}" ;;
esac

# The wheels do not declare all of their build-time dependencies, so check
# the ones the generators import / find_package() themselves.
missing=""
for pkg in ament_cmake ament_cmake_ros rosidl_default_generators rosidl_core_generators \
           python_cmake_module ament_cmake_include_directories ament_cmake_gmock \
           ament_cmake_gtest ament_cmake_pytest std_msgs; do
  [ -d "$VENV/share/$pkg/cmake" ] || missing="$missing $pkg"
done
"$PY" -c 'import catkin_pkg, ament_package, setuptools, numpy, em, lark' 2>/dev/null \
  || missing="$missing (python: catkin_pkg/ament_package/setuptools/numpy/empy/lark)"
[ -z "$missing" ] || die "missing in $VENV:$missing
  fix: pip install -r $HERE/requirements-ackermann.txt"

# Where the headers of *this* interpreter and numpy really are. The wheels'
# exported CMake files instead name the wheel build machine's paths
# (/opt/python/cp311-cp311/...), which do not exist here.
PY_INC=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
NUMPY_INC=$("$PY" -c 'import numpy; print(numpy.get_include())')
[ -f "$PY_INC/Python.h" ] || die "Python.h not found in $PY_INC (Debian system python: apt-get install -y python3-dev)"

# ---------------------------------------------------------------- build
TMP=$(mktemp -d "${TMPDIR:-/tmp}/ackermann_msgs.XXXXXX")
if [ "${ACK_KEEP_BUILD:-0}" = 1 ]; then
  note "keeping build directory $TMP"
else
  trap 'rm -rf "$TMP"' EXIT
fi
LOG="$TMP/build.log"

# Instead of sed-ing pip-owned files in the venv (which would change someone
# else's environment and break pip's RECORD hashes), we repair the stale
# absolute paths in memory: this file is included right after project() and
# defers a pass over every imported target to the end of the configure
# step, i.e. after rosidl_generate_interfaces() has find_package()d
# everything. Missing python/numpy include dirs are swapped for the real
# ones, other missing include dirs are dropped, and missing absolute library
# files are looked up again by file name (or dropped). It is a no-op for
# paths that exist, so it is harmless once the wheels are fixed upstream.
cat > "$TMP/fix_imported_paths.cmake" <<'EOF'
function(_ack_fix_imported_paths)
  get_directory_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_inc ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(_inc)
      set(_new "")
      set(_changed FALSE)
      foreach(_d IN LISTS _inc)
        if(IS_ABSOLUTE "${_d}" AND NOT EXISTS "${_d}")
          set(_changed TRUE)
          if(_d MATCHES "/include/python3\\.[0-9]+m?$")
            list(APPEND _new "${ACK_PYTHON_INCLUDE_DIR}")
          elseif(_d MATCHES "/numpy/(_core|core)/include$")
            list(APPEND _new "${ACK_NUMPY_INCLUDE_DIR}")
          else()
            message(STATUS "ack-fix: ${_t}: dropping missing include dir ${_d}")
          endif()
        else()
          list(APPEND _new "${_d}")
        endif()
      endforeach()
      if(_changed)
        list(REMOVE_DUPLICATES _new)
        message(STATUS "ack-fix: ${_t}: include dirs -> ${_new}")
        set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_new}")
      endif()
    endif()
    get_target_property(_libs ${_t} INTERFACE_LINK_LIBRARIES)
    if(_libs)
      set(_new "")
      set(_changed FALSE)
      foreach(_l IN LISTS _libs)
        if(IS_ABSOLUTE "${_l}" AND NOT EXISTS "${_l}")
          set(_changed TRUE)
          get_filename_component(_name "${_l}" NAME)
          find_library(_found NAMES "${_name}" NO_CACHE)
          if(_found)
            list(APPEND _new "${_found}")
          else()
            message(STATUS "ack-fix: ${_t}: dropping missing library ${_l}")
          endif()
          unset(_found)
        else()
          list(APPEND _new "${_l}")
        endif()
      endforeach()
      if(_changed)
        set_target_properties(${_t} PROPERTIES INTERFACE_LINK_LIBRARIES "${_new}")
      endif()
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _ack_fix_imported_paths)
EOF

# The build must see the venv's ament/rosidl packages: ament's resource index
# lookups read AMENT_PREFIX_PATH, find_package() reads CMAKE_PREFIX_PATH.
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
cmake_prefix_path=$(printf '%s' "$AMENT_PREFIX_PATH" | tr ':' ';')

run() {  # run a step quietly; show the log tail if it fails
  if ! "$@" >>"$LOG" 2>&1; then
    tail -n 80 "$LOG" >&2
    die "step failed: $* (full log: $LOG; rerun with ACK_KEEP_BUILD=1 to keep it)"
  fi
}

t0=$(date +%s%N)
note "configuring (log: $LOG)"
# Notes on the options:
# - Python3_EXECUTABLE / *_INCLUDE_DIR pin FindPython3 to the venv
#   interpreter (its catkin_pkg, empy, numpy) rather than /usr/bin/python3.
# - BUILD_TESTING=OFF: skip the lint tests rosidl would otherwise register.
# - INSTALL_RPATH: libraries find each other in PREFIX/lib, and the Python
#   extension modules in PREFIX/lib/python3.X/site-packages/ackermann_msgs
#   find PREFIX/lib, without relying on LD_LIBRARY_PATH alone.
# - No CMAKE_BUILD_TYPE: unoptimised C compiles fastest; these are tiny
#   (de)serialisers where -O2 buys nothing measurable.
run cmake -S "$SRC" -B "$TMP/build" \
  -DCMAKE_INSTALL_PREFIX="$PREFIX" \
  -DCMAKE_PREFIX_PATH="$cmake_prefix_path" \
  -DCMAKE_PROJECT_INCLUDE="$TMP/fix_imported_paths.cmake" \
  -DACK_PYTHON_INCLUDE_DIR="$PY_INC" \
  -DACK_NUMPY_INCLUDE_DIR="$NUMPY_INC" \
  -DPython3_EXECUTABLE="$PY" \
  -DPython3_FIND_VIRTUALENV=FIRST \
  -DPython3_INCLUDE_DIR="$PY_INC" \
  -DPython3_NumPy_INCLUDE_DIR="$NUMPY_INC" \
  -DBUILD_TESTING=OFF \
  -DCMAKE_INSTALL_RPATH='$ORIGIN;$ORIGIN/../../..'

note "building"
run cmake --build "$TMP/build" -j "$(nproc 2>/dev/null || echo 2)"

# Remove an earlier install first so that files of a previous message set
# cannot linger; only ackermann_msgs' own paths are touched.
rm -rf "$PREFIX/share/ackermann_msgs" "$PREFIX/include/ackermann_msgs"
rm -f "$PREFIX"/lib/libackermann_msgs__*.so
rm -rf "$PREFIX"/lib/python3*/site-packages/ackermann_msgs "$PREFIX"/lib/python3*/site-packages/ackermann_msgs-*.egg-info
find "$PREFIX/share/ament_index/resource_index" -type f -name ackermann_msgs -delete 2>/dev/null || true

note "installing into $PREFIX"
run cmake --install "$TMP/build"
t1=$(date +%s%N)

# ament_cmake_python chose the site dir (lib/python3.X/site-packages);
# read it back from the install instead of guessing.
pkg_dir=$(find "$PREFIX" -path '*-packages/ackermann_msgs' -type d | head -n 1)
[ -n "$pkg_dir" ] || die "installed Python package not found under $PREFIX"
SITE=$(dirname "$pkg_dir")

# ---------------------------------------------------------------- env.sh
# POSIX sh, safe to source repeatedly (no duplicate entries). The venv is
# recorded because the extension modules are built against its Python/numpy.
cat > "$PREFIX/env.sh" <<EOF
# Generated by tools/build_ackermann_msgs.sh -- source this file.
# Makes the locally built ackermann_msgs visible to Python/rclpy.
# Built against venv: $VENV
_ack_prepend() {
  eval "_ack_cur=\\\${\$1:-}"
  case ":\$_ack_cur:" in
    *":\$2:"*) ;;
    *) eval "export \$1=\"\\\$2\\\${_ack_cur:+:\\\$_ack_cur}\"" ;;
  esac
}
_ack_prepend AMENT_PREFIX_PATH "$VENV"
_ack_prepend AMENT_PREFIX_PATH "$PREFIX"
_ack_prepend PYTHONPATH "$SITE"
_ack_prepend LD_LIBRARY_PATH "$PREFIX/lib"
unset -f _ack_prepend
unset _ack_cur
EOF

# ---------------------------------------------------------------- smoke test
# Load the message classes and their C typesupport in a fresh process using
# only env.sh. This opens no DDS participant, so it sends nothing anywhere.
if ! ( . "$PREFIX/env.sh" && "$PY" -c '
from ackermann_msgs.msg import AckermannDrive, AckermannDriveStamped
for cls in (AckermannDrive, AckermannDriveStamped):
    type(cls).__import_type_support__()
    assert type(cls)._TYPE_SUPPORT is not None, cls
m = AckermannDriveStamped()
m.drive.speed = 1.0
assert m.drive.speed == 1.0
' ) >>"$LOG" 2>&1; then
  tail -n 40 "$LOG" >&2
  die "installed package failed its import check"
fi

gen_ms=$(( (t1 - t0) / 1000000 ))
note "done: generation (configure+build+install) took $((gen_ms / 1000)).$(printf '%03d' $((gen_ms % 1000))) s"
cat <<EOF

To use it:
  . "$PREFIX/env.sh"
which is equivalent to:
  export AMENT_PREFIX_PATH="$PREFIX:$VENV\${AMENT_PREFIX_PATH:+:\$AMENT_PREFIX_PATH}"
  export PYTHONPATH="$SITE\${PYTHONPATH:+:\$PYTHONPATH}"
  export LD_LIBRARY_PATH="$PREFIX/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
(set LD_LIBRARY_PATH before Python starts; the dynamic loader reads it only then.)
EOF
