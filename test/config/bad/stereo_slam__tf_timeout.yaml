# expect: 'tf_timeout_s': must be in
tf_timeout_s: -0.5
