# expect: 'time_jump': must be one of 'reset' 'drop'
time_jump: ignore
