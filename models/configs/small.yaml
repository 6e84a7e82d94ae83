# Model settings for `wts train --config models/configs/small.yaml` (docs/network.md, preset "small").
# --model sets the architecture and the robot's sizes (dof, num_keypoints, graph-eef's robot_nodes) come from
# the datasets, so only the preset and per-field overrides belong here. Any field of the preset table can be
# overridden, e.g. {G: 64, max2: 16}; unknown fields are an error naming them.
preset: small       # SA1 (0.25, max 256, r 4 cm, K 16), SA2 (0.125, max 32, r 12 cm, K 16), a/b/C 32/64/128, G 128
overrides: {}
