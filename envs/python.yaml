# Used only with --use-conda; the default setup takes these from Debian (scripts/setup.sh).
channels:
  - conda-forge
dependencies:
  - python=3.11
  - h5py=3.7
  - matplotlib=3.6
  - numpy=1.24
  - pandas=1.5
  - pyyaml
