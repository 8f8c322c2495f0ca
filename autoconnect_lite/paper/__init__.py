"""The paper in miniature (lesson 07): its tables rebuilt from the shipped checkpoints, and
the ablations that compare checkpoints on the same test characters.

- :mod:`.tables`: Tables 1–4 of the paper, side by side with this project's numbers;
- :mod:`.ablation`: several RigFormer checkpoints on one test split, paired bootstrap;
- :mod:`.shipped`: the shipped figures the lessons quote (training summaries and logs, the
  DPO ablation, the skinning comparison), read from the files beside the checkpoints.

Explained in lesson 07; :mod:`.shipped` also in lessons 02, 04 and 05.
"""
