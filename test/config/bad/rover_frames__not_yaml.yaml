# expect: not valid YAML
frames: [ {parent: base_link, child: cam
