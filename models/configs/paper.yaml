# Model settings for `wts train --config models/configs/paper.yaml`: the paper's sizes (Appendix B:
# 256-d node features, ~3 % of the points kept by the two set abstraction layers; docs/network.md preset
# "paper"). --model sets the architecture; dof, num_keypoints and robot_nodes come from the datasets.
preset: paper       # SA1 (0.25, max 512, r 4 cm, K 32), SA2 (0.125, max 64, r 12 cm, K 32), a/b/C 64/128/256, G 256
overrides: {}
