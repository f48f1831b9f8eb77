# expect: 'timeout_s': must be positive
groups: [{title: x, reference_frame: base_link, frames: [arm_base]}]
timeout_s: -3
