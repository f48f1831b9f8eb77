# expect: view_chain.max_translation_disagreement_px
view_chain:
  enabled: true
  max_translation_disagreement_px: -5
