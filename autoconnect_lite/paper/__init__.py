"""The paper in miniature (lesson 07): its tables rebuilt from the shipped checkpoints, and
the ablations that compare checkpoints on the same test characters.

- :mod:`.tables`: Tables 1–4 of the paper, side by side with this project's numbers;
- :mod:`.ablation`: several RigFormer checkpoints on one test split, paired bootstrap.

Explained in lesson 07.
"""
