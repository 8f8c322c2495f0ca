"""Pre-training RigFormer (lesson 02): training sets cached from the zoo, the paper's
augmentations, the training loop, and sampling skeletons from a trained model.

- :mod:`.data`: cached character sets and batches;
- :mod:`.augment`: the paper's augmentations of one example (settings in
  :class:`autoconnect_lite.model.Augmentation`, part of the config);
- :mod:`.occupancy`: shape pre-training, the point encoder taught occupancy before any
  rigging (``train-shape``, ``train-rig --shape-encoder``);
- :mod:`.train`: the pre-training loop (DDP-aware), built on :mod:`autoconnect_lite.runs`;
- :mod:`.sample`: generation with grammar-constrained decoding, and scoring it on the zoo;
- :mod:`.error_analysis`: how much of the joint error is placement and how much topology.

Explained in lesson 02.
"""
