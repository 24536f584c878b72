#!/usr/bin/env bash
# Set up gridnav on a fresh Debian 12 machine: system packages (Eigen, GoogleTest, ROS 1 from
# Debian), a virtual environment in .venv that sees Debian's rospy, the test tools (pytest, and
# pybind11-stubgen and mypy for the type stub, see scripts/gen-stubs.sh; evo, the trajectory
# evaluation tool that tests/test_tum.py runs on --tum output; ruff and clang-format for
# scripts/lint.sh; Dask distributed, pyarrow, pandas and Optuna for gridnav sweep / tune, the
# "sweep" extra of pyproject.toml), and the package itself.
# Then `source scripts/env.sh` to use it (the venv, and ros1_node on ROS_PACKAGE_PATH).
# Idempotent: rerunning only installs what is missing.  Run as root (or with sudo available).
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  python3 python3-dev python3-venv python3-pip
  libeigen3-dev libgtest-dev
  python3-rospy python3-rosbag python3-rosmaster python3-roslaunch python3-rostopic rosout
  rosbash rospack-tools catkin
  python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-std-msgs python3-diagnostic-msgs
  python3-tf2-msgs python3-diagnostic-updater
  python3-genpy python3-yaml
  clang-format
)
# clang-format: scripts/lint.sh checks the C++ layout (.clang-format) with it.
# rosbash: rosrun (it brings rospack-tools, for rospack, and catkin, for catkin_find; both
# are named so that the list says what is used).  python3-tf2-msgs: lets rostopic, rosbag and
# rviz decode /tf.  python3-diagnostic-updater: the node's /diagnostics.
# source scripts/env.sh afterwards for rosrun / roslaunch by package name.

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing Debian packages: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# roslaunch resolves the machine "localhost"; minimal images (containers, debootstrap) may lack it.
if ! getent hosts localhost >/dev/null 2>&1; then
  echo "[setup] adding '127.0.0.1 localhost' to /etc/hosts (roslaunch needs it)"
  echo "127.0.0.1 localhost" | $SUDO tee -a /etc/hosts >/dev/null
fi

# Debian's rospy serves /usr/bin/python3: the venv must be built on it and see its site-packages.
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import rospy" 2>/dev/null; then
  echo "[setup] creating .venv on /usr/bin/python3 (with system site-packages for rospy)"
  rm -rf .venv
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q "scikit-build-core>=0.10" "pybind11>=3.0" "numpy>=1.22" "matplotlib>=3.5" \
  "rosbags>=0.9.20,<0.12" "tomli-w>=1.0" "scipy>=1.7" "pytest>=7" "pybind11-stubgen==3.0.0" "mypy>=1.10" \
  "hypothesis>=6" "evo>=1.38,<2" "ruff==0.8.6" \
  "dask[distributed]>=2024.1" "pyarrow>=14" "pandas>=2.0" "optuna>=3.5"
echo "[setup] building and installing gridnav"
.venv/bin/python -m pip install -q --no-build-isolation .
.venv/bin/python -c "import gridnav, rospy; print('[setup] gridnav', gridnav.__version__, 'ready in .venv')"
