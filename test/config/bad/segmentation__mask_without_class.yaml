# expect: 'masks[0].class': missing (required)
model: /models/x.onnx
masks: [{threshold: 0.5}]
