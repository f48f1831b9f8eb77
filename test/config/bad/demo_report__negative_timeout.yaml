# expect: 'timeout_s': must be positive
frames: [base_link]
timeout_s: -3
