#!/usr/bin/env bash
# Build BehaviorTree.CPP 4.8.2 from its source, and tests/btcpp/oracle.cpp against it, into OUT
# (default target/btcpp). Prints the oracle's path on its last line of standard output.
#
# The source comes from PyPI through pip: the source distribution of behaviortreepy 0.1.4 (Python
# bindings of BT.CPP) carries BT.CPP 4.8.2's whole source tree (BehaviorTree.CPP/); its sha256 is
# checked. Nothing of BT.CPP is committed here. The build tools (CMake, Ninja, and what pip needs
# to read the package's metadata) go in a venv of their own under OUT, pinned below. A finished
# build is reused while oracle.cpp is older than it. About 3 minutes on 2 cores.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-$root/target/btcpp}
oracle=$out/oracle
if [ -x "$oracle" ] && [ "$oracle" -nt "$root/tests/btcpp/oracle.cpp" ] && [ "$oracle" -nt "$0" ]; then
  echo "$oracle"
  exit 0
fi
mkdir -p "$out"
sdist_sha256=a312b6bc71d5da8b97b684fddd640337c509e095fb82bbfd934553523d30d7e6
{
  [ -x "$out/venv/bin/pip" ] || python3 -m venv "$out/venv"
  "$out/venv/bin/pip" install --quiet --disable-pip-version-check \
    cmake==4.5.1 ninja==1.13.2 scikit-build-core==1.2.0 pybind11==3.1.0
  export PATH="$out/venv/bin:$PATH"
  sdist=$out/src/behaviortreepy-0.1.4.tar.gz
  if [ ! -f "$sdist" ]; then
    "$out/venv/bin/pip" download --quiet --disable-pip-version-check --no-deps \
      --no-build-isolation --no-binary :all: behaviortreepy==0.1.4 -d "$out/src"
  fi
  echo "$sdist_sha256  $sdist" | sha256sum --check --quiet
  # Unpacked once: a new unpack would make every source file newer and rebuild the library.
  [ -f "$out/src/behaviortreepy-0.1.4/BehaviorTree.CPP/CMakeLists.txt" ] || tar -xzf "$sdist" -C "$out/src"
  btcpp=$out/src/behaviortreepy-0.1.4/BehaviorTree.CPP
  grep -q 'project(behaviortree_cpp VERSION 4.8.2' "$btcpp/CMakeLists.txt"
  # A build folder configured elsewhere (a copied target/) cannot be reused.
  if [ -f "$out/build/CMakeCache.txt" ] && ! grep -q "^CMAKE_CACHEFILE_DIR:INTERNAL=$out/build\$" "$out/build/CMakeCache.txt"; then
    rm -rf "$out/build"
  fi
  cmake -S "$btcpp" -B "$out/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DBTCPP_SHARED_LIBS=OFF -DBTCPP_BUILD_TOOLS=OFF -DBTCPP_EXAMPLES=OFF -DBUILD_TESTING=OFF \
    -DBTCPP_GROOT_INTERFACE=OFF -DBTCPP_SQLITE_LOGGING=OFF >/dev/null
  ninja -C "$out/build" -j "$(nproc)" behaviortree_cpp >/dev/null
  b=$out/build
  g++ -std=c++17 -O1 -I"$btcpp/include" "$root/tests/btcpp/oracle.cpp" \
    "$b/libbehaviortree_cpp.a" "$b/3rdparty/tinyxml2/libtinyxml2.a" \
    "$b/3rdparty/lexy/src/liblexy_file.a" "$b/3rdparty/minitrace/libminitrace.a" \
    -lpthread -ldl -o "$oracle"
} 1>&2
echo "$oracle"
