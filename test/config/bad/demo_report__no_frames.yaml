# expect: 'frames': missing (required)
reference_frame: base_link
