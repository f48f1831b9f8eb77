# The simulated arm node: a toolpoint camera on an arm over a rock surface (the plane z = 0 of
# arm_base) and a context (mast) camera looking straight down at it, for the toolpoint servo's
# tests and demo. Values are world::SimulatedArmConfig's defaults except the toolpoint camera's
# image size (480x360 instead of the paper's 960x720: a quarter of the rendering, at every move)
# and the start pose. The context image is rendered once, at the paper's 960x720: at 0.3 m the
# toolpoint camera's footprint is then 192x144 context pixels, enough detail to register onto.
seed: 1                          # the rock surface
relief_m: 0.004                  # surface relief [m]
surface_half_size_m: 0.85        # square of rock with relief about arm_base's origin [m] (texture beyond)
surface_resolution_m: 0.002      # heightfield cell [m]
light: ideal                     # ideal: the toolpoint camera under the context camera's sun | changed: under changed_sun
changed_sun:
  azimuth_deg: 280.0             # sun direction for light: changed [deg, from +x towards +y]
  elevation_deg: 35.0            # [deg]
modality: visible                # toolpoint camera: visible (shaded by the sun) | albedo (reflectance only: an x-ray-like instrument)
context_camera:                  # the mast camera, looking straight down
  x_m: 0.0                       # optical centre over the surface, in arm_base [m]
  y_m: 0.0
  height_m: 1.5                  # above the surface [m] (the paper's stand-off)
  hfov_deg: 54.0                 # horizontal field of view [deg]
  width: 960                     # [px]
  height: 720                    # [px]
  sun_azimuth_deg: 100.0         # its light [deg]
  sun_elevation_deg: 55.0        # [deg]
toolpoint_camera:
  hfov_deg: 54.0                 # the paper's Table 4 camera [deg]
  width: 480                     # [px]
  height: 360                    # [px]
  noise_seed: 3                  # image noise
workspace:                       # the toolpoint camera's optical centre stays in this box of arm_base [m]
  min_m: [-0.5, -0.5, 0.1]
  max_m: [0.5, 0.5, 1.6]
start_pose:                      # where the toolpoint camera starts, looking down
  xyz_m: [0.06, -0.05, 0.6]      # optical centre in arm_base [m]
  roll_deg: 10.0                 # about its optical axis [deg]
tf_calibration_error:            # tf shows arm_base -> toolpoint as T_true * T_error (hand-eye calibration error)
  xyz_m: [0.0, 0.0, 0.0]         # [m]
  rpy_rad: [0.0, 0.0, 0.0]       # [rad], fixed axes as rover_frames
camera_mount:                    # toolpoint -> toolpoint_camera_optical_frame (config/rover_frames.yaml's)
  xyz_m: [-0.05, 0.0, 0.03]
  rpy_rad: [-1.5707963267948966, 0.0, -1.5707963267948966]
camera_mount_source: config      # config: publish camera_mount as static tf | tf: read it from tf (rover_frames publishes it)
frames:
  arm_base: arm_base
  toolpoint: toolpoint
  toolpoint_camera: toolpoint_camera_optical_frame
  context_camera: mast_camera_optical_frame   # static from arm_base; rename it when rover_frames publishes the mast camera
image_rate_hz: 1.0               # toolpoint images periodically [Hz] (a servo goal's first registration waits for one)
publish_after_move: true         # a toolpoint image after each setpoint and each end of a twist
tf_rate_hz: 20.0                 # arm_base -> toolpoint, also along a running twist [Hz]
twist_timeout_s: 3.0             # a twist not renewed or zeroed for this long stops the arm [s]
