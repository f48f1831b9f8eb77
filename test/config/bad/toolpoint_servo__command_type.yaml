# expect: 'command_type': must be one of 'pose' 'twist'
command_type: velocity
