#!/usr/bin/env bash
# Installs the Debian packages rayspace needs to build, test and run its demo.
# Idempotent and quiet: prints nothing and touches nothing when all are present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev        # glc/: fixed-size linear algebra
  libopencv-dev        # calib/: calibration, undistortion; remap baseline
  libceres-dev         # mosaic/: sampling-plane fitting; calib/: bundle refinement
  libopenimageio-dev   # io/: PNG/TIFF/EXR files, ImageCache for large sequences
  libpng-dev           # io/: quiet libpng handlers for OpenImageIO's PNG structs
  openimageio-tools    # tests: oiiotool --info -v reads the ray export's channel names
  python3-imath        # silences a CMake warning from Debian's Imath config
  libembree-dev        # scene/: ray tracing
  libtbb-dev           # parallel loops
  libcli11-dev         # cli/: subcommands
  nlohmann-json3-dev   # sequence, layout and report files
  libtinyobjloader-dev # scene/: OBJ meshes
  libplplot-dev        # apps/: the trade plot (time against PSNR)
  plplot-driver-cairo  # PLplot's PNG device (pngcairo) for that plot
  libgtest-dev libgmock-dev libbenchmark-dev
  opencv-doc           # real test images (chessboard left01..14.jpg, Middlebury aloe stereo pair)
  colmap               # tests: a model written by COLMAP itself
  povray               # tests: a flight rendered by POV-Ray, imported as a COLMAP model
  python3-numpy        # tests: the .npy ray export read back by NumPy (/usr/bin/python3)
  clang-format         # scripts/check-format.sh: the CI style check (.clang-format)
  clang libclang-rt-14-dev  # scripts/sanitize.sh, scripts/fuzz.sh: ASan/UBSan, libFuzzer
  slurm-wlm munge      # tests: rayspace slurm on a single-node cluster (scripts/slurm_test.sh)
  ffmpeg               # tests: ffprobe reads back animate --video (H.264: OpenCV videoio, libx264)
  python3              # scripts/bench.sh: benchmark results to docs/benchmarks.md
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
