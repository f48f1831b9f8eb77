# expect: unknown config key 'servo.gains.scale.kP'
servo:
  gains:
    scale: {kP: 0.05}
