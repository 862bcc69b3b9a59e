#!/usr/bin/env bash
# Installs the Debian packages the build, the pipeline and the tests need.
# Cheap when everything is present, so .ci/run can call it on every run.
set -euo pipefail

export DEBIAN_FRONTEND=noninteractive

packages=(
  build-essential cmake g++ pkg-config
  libeigen3-dev libhdf5-dev libyaml-cpp-dev libcli11-dev libfmt-dev nlohmann-json3-dev libgtest-dev
  libssl-dev libhwy-dev
  snakemake python3-matplotlib python3-pandas python3-h5py python3-numpy python3-pytest
  hdf5-tools
  paraview python3-paraview
  slurmctld slurmd slurm-client munge
  # The tests' other CPUs (tests/python/test_emulated_cpus.py): QEMU's user-mode emulator.
  qemu-user
  # The paper (rule paper): pdflatex, latexmk, and the LaTeX packages paper/paper.tex uses
  # (geometry, amsmath, graphicx, booktabs, caption, hyperref, lmodern).
  texlive-latex-base texlive-latex-recommended latexmk lmodern
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$p")
  fi
done

if (( ${#missing[@]} == 0 )); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
# The lock timeout waits out a concurrent apt run instead of failing at once.
apt_get=(apt-get -o DPkg::Lock::Timeout=600)
"${apt_get[@]}" update
# No Recommends: they pull cwltool, imagemagick, kubernetes clients and other things nothing here uses.
"${apt_get[@]}" install -y --no-install-recommends "${missing[@]}"
