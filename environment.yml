# Conda environment for autoconnect-lite: the same dependencies as pyproject.toml
# (tests/test_packaging.py holds the two together). Create it with
#   conda env create -f environment.yml && conda activate autoconnect-lite
name: autoconnect-lite
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - numpy>=1.26
      - scipy>=1.11
      - torch>=2.2
      - trimesh>=4.0
      - rtree>=1.2
      - embreex>=2.17; platform_machine == 'x86_64'
      - scikit-image>=0.22
      - networkx>=3.0
      - potpourri3d>=1.0
      - zss>=1.2
      - pygltflib>=1.16
      - safetensors>=0.4
      - tqdm>=4.66
      - matplotlib>=3.8
      - pyvista[jupyter]>=0.44
      - ipywidgets>=8.1
      - jupyterlab>=4.0
      - pytest>=8.0
      - pytest-xdist>=3.5
      - hypothesis>=6.100
      - nbval>=0.11
      - pyyaml>=6.0
      - -e .
