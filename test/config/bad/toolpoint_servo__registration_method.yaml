# expect: 'registration.method': must be one of
registration:
  method: surf
