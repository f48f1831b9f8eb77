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
view_chain:
  enabled: true                  # each view also onto the previous one, same light: the direct registration, with few inliers under
                                 # another sun, is replaced when it fails or disagrees (trials: 16 and 20 of 20, 13 and 15 without)
servo:
  open_loop: true                # every move from the registration and the field of view, no PID
  stop:
    scale: 0.03
    rotation_deg: 3.0
    translation_px: 15.0
