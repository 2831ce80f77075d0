%YAML:1.0
# The shipped depth configuration: the one scripts/demo, the tests and the CPU figure use.
# DIS FAST on the gradient message's level 1 (256x256 for a 512x512 camera), measured against
# the frame 4 estimates back (120 Hz: about 1 px of translational flow per frame pair, 4 px
# over the gap). Every parameter: doc/ros_api.md (DepthMapNodelet, TranslationalFlowNodelet).
level: 1
flow_method: "dis"
dis_preset: "fast"
dis_finest_scale: 1
min_gradient: 0.002
reference_gap: 4
