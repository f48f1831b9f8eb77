# expect: 'masks[0].threshold': must be in [0, 1]
model: /models/x.onnx
masks: [{class: rock, threshold: 1.5}]
