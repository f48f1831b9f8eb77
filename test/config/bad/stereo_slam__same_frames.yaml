# expect: 'frames.odom': map, odom and base_link must be three different frames
frames:
  odom: map
