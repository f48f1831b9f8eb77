# expect: 'light': must be one of 'ideal' 'changed'
light: dusk
