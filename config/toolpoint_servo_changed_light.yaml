# The toolpoint servo under changed light (the paper's section 4.5): SeqSLAM for every
# registration, open-loop moves and Table 6's looser stopping criteria. Loaded over
# config/toolpoint_servo.yaml (toolpoint_servo.launch config:=...): only what differs.
registration:
  method: seqslam
  reference_crop_factor: 1.25    # a tighter crop about the prediction: under another sun the shading that SeqSLAM matches
                                 # changes, and fewer look-alike places are left to match (toolpoint_servo_trials)
  seqslam:
    patch_norm_size: 241         # normalise over most of the 400 px image, not 11 px: another sun turns the fine relief
    patch_size: 81               # shading, the large albedo patches stay; larger patches see more of them (trials below)
    search_radius_px: 20         # each trajectory matched within 20 working px of where the prior puts it: the tf prior and the
                                 # measured distance (servo.distance_from_motion) know where the view is
view_chain:
  enabled: true                  # each view also onto the previous one, same light: the direct registration, with few inliers under
                                 # another sun, is replaced when it fails or disagrees (trials: 16 and 20 of 20, 13 and 15 without)
servo:
  open_loop: true                # every move from the registration and the field of view, no PID
  distance_from_motion:
    enabled: true                # the distance measured by the moves and the view chain, not the estimates (trials in the README)
    probe_m: 0.15                # the first move backs off 0.15 m to measure it: the first registration used has the true scale
  stop:
    scale: 0.03
    rotation_deg: 3.0
    translation_px: 15.0
