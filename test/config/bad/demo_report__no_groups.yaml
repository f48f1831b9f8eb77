# expect: 'groups': missing (required)
timeout_s: 3
