# expect: 'frames.arm_base'
frames:
  arm_base: /arm_base
