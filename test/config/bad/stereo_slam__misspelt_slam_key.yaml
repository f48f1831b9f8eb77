# expect: unknown config key 'slam.keyframe_disparty'
slam:
  keyframe_disparty: false
