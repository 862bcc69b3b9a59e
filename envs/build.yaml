# Used only with --use-conda; the default setup takes these from Debian (scripts/setup.sh).
channels:
  - conda-forge
dependencies:
  - cmake=3.25
  - cxx-compiler
  - eigen=3.4
  - hdf5=1.10
  - yaml-cpp=0.7
  - cli11=2.1
  - fmt=9.1
  - nlohmann_json=3.11
  - gtest=1.12
