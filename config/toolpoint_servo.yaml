# The toolpoint servo node (action ~servo_to_target). Values here are the defaults of
# ToolpointServoConfig, RegistrationOptions (but the crop and the scale search) and ServoOptions (the
# paper's Tables 3, 5 and 6, ideal light); config/toolpoint_servo_changed_light.yaml has the
# paper's changed-light settings.
command_type: pose               # pose: PoseStamped setpoint of the toolpoint in arm_base (toolpoint_setpoint)
                                 # twist: TwistStamped in the toolpoint camera frame (toolpoint_twist), held command_period_s
command_period_s: 1.0            # twist: how long each velocity is held before a zero twist [s]
settle_s: 0.0                    # a toolpoint image counts when stamped this long after a move was sent (pose) or ended (twist) [s]:
                                 # the time the arm takes to get there and be still (0 for simulated_arm, which moves at once)
context_distance_m: 1.5          # context camera to the surface along its axis, when a goal gives 0 [m]
standoff_distance_m: 0.3         # goal with an empty roi: the region the toolpoint camera sees from this distance [m]
reference_margin: 0.25           # the context crop registered onto: ROI and predicted view, grown by this fraction per side
prior_translation_from_tf: true  # the first registration's prior translation from tf is known: the reference is cropped about it
                                 # and the translation criterion applies (false: scale and rotation only)
frames:
  arm_base: arm_base                                  # frame of pose setpoints
  toolpoint: toolpoint                                # the frame a setpoint places
  toolpoint_camera: toolpoint_camera_optical_frame    # when toolpoint images carry no frame_id
  context_camera: mast_camera_optical_frame           # when a goal's context image carries none
tf_timeout_s: 0.5                # wait for a transform [s]
camera_info_timeout_s: 2.0       # wait at a goal's start for the toolpoint camera_info [s]; none: the goal is aborted
image_timeout_s: 10.0            # wait for a toolpoint image newer than the settle time [s]; none: aborted
publish_overlay: true            # ~overlay: the context image with the ROI, the searched crop and the current view
registration:                    # toolpoint image (query) onto the context image (reference), by MSAC on correspondences
  method: seqslam                # seqslam (the paper's intra-image SeqSLAM) | sift | orb | akaze
  max_dimension_px: 400          # x_res, y_res: the pre-scaled query resized to this largest side [px]
  passes: 3                      # > 1: register again with the estimate as the prior (removes SeqSLAM's rotation bias); 1: the paper
  rotation_search_deg: 4.0       # the first pass also tries the prior's rotation +- multiples of rotation_step_deg up to this [deg]
  rotation_step_deg: 4.0         # [deg]
  reference_crop_factor: 2.0     # > 0 (prior translation known): the reference cropped to this many query footprints about the
                                 # prediction (the library's default is 0)
  scale_steps: 3                 # the first pass also tries the prior's scale times scale_step^k, |k| <= this (library: 0)
  scale_step: 1.2
  scale_search_on_failure: true  # true: the other scales only when the prior's gives no accepted registration, nearest first
  max_reference_ratio: 2.5       # the query gets max_dimension_px, the reference the same ratio up to this many times it (1: the paper)
  seqslam:                       # Table 3
    patch_norm_size: 11          # P_size: local patch normalisation window [px]
    patch_norm_min_std: 0.1      # sigma_min of the normalisation (intensities in [0, 1])
    border_fraction: 0.1         # b: trajectory starts this fraction of the image away from its border
    patch_size: 41               # s: compared patch [px]
    trajectory_points: 6         # q: patches along each diagonal trajectory
    trajectory_length: 100       # z: its horizontal and vertical extent [px]
    trajectory_step: 20          # step between trajectory starts in u and v [px]
    difference: ssd              # ssd (FFT correlation, fast) | sad (the paper's, direct, slow)
    contrast_invariant: false    # ssd: also match contrast-reversed trajectories (visible against x-ray / infrared)
    representation: intensity    # intensity (the paper) | gradient (smoothed gradient magnitude: edges survive a modality change)
                                 # | mind (8 channels of local self-similarity: structure, not brightness)
    search_radius_px: 0          # 0: search the whole reference; > 0: within this of the prior's prediction (prior translation known)
    threads: 1                   # 0 = all cores
  features:                      # sift, orb, akaze
    max_features: 2000
    ratio: 0.8                   # Lowe's ratio test
  msac:
    iterations: 2000
    threshold_px: 3.0            # inlier distance in the resized images [px]
    seed: 1                      # deterministic sampling
    refine: true                 # least squares on the inliers afterwards
  criteria:                      # the paper's match criteria, on the residual after the prior
    max_scale_deviation: 0.15    # |s - 1|
    max_rotation_deg: 10.0       # |theta| [deg]
    max_translation_px: 80.0     # the query centre within this of the prior's [px of the context image]
    min_inliers: 6
    scale_about_hypothesis: true   # with scale_steps: |s - 1| judged against the scale hypothesis, not the prior's scale
                                   # (false, the library's: against the prior's, the paper's)
view_chain:                      # each view also registered onto the previous accepted one (same camera, same light), composed
                                 # with that one's registration onto the context: the direct registration's prior, and what
                                 # replaces it when it fails or disagrees by more than the following
  enabled: false                 # false: the paper (every registration the direct one); the changed-light config turns it on
  max_scale_disagreement: 0.05   # |s_direct / s_chained - 1|
  max_rotation_disagreement_deg: 3.0
  max_translation_disagreement_px: 30.0  # of the view's centre [px of the toolpoint image]
  registration: {}               # of a view onto the previous one: keys as registration's, over its defaults above (not the
                                 # changed-light config's, whose broad normalisation is for another light)
servo:
  gains:                         # Table 5
    scale: {kp: 0.05, ki: 0.0, kd: 0.0}            # [m per unit of scale error]
    rotation: {kp: 0.5, ki: 0.0, kd: 0.0}          # [rad per rad]
    translation: {kp: 0.00005, ki: 0.0, kd: 0.00001}  # [m per px]
  stop:                          # Table 6, ideal light
    scale: 0.01                  # |s - 1| under this
    rotation_deg: 1.0            # |theta| under this [deg]
    translation_px: 5.0          # target-view centre within this of the image centre [px]
  initial_estimate: true         # first move from the registration and the field of view (Experimental Process 1)
  open_loop: false               # every move as the first one, no PID (the paper's changed-light runs)
  max_step_m: 0.05               # PID moves clipped to this translation [m]
  max_step_rad: 0.2              # ... and rotation [rad]
  max_initial_step_m: 1.0        # the first (and open-loop) moves clipped to this [m]
  max_initial_step_rad: 3.141592653589793  # ... [rad]
  min_distance_m: 0.05           # implausible: a registration putting the target view nearer than this [m]
  max_distance_m: 3.0            # ... or farther [m]
  max_scale_jump: 0.5            # implausible: |s - 1| above this after a move
  max_iterations: 100            # registrations per goal (a goal's max_iterations replaces it)
  max_failed_registrations: 1    # consecutive failed registrations that abort (1: the first)
  distance_from_motion:          # the distance measured by the arm's moves: after a move t_z along the axis the view maps onto
                                 # the previous one (view_chain's registration) with scale d_new / d_old, so d_old = t_z / (1 - scale)
    enabled: false               # false: the paper (the distance estimates); the changed-light config turns it on (needs view_chain)
    probe_m: 0.0                 # > 0: the first move backs off this far along the axis to measure (the first view's registration unused) [m]
    min_scale_change: 0.1        # a move that changes the scale less measures nothing
    max_scale_disagreement: 0.1  # a registration whose scale is further off the measured one is made again under it, then refused;
                                 # a nearer one is followed with the measured scale
