# expect: view_chain.registration.seqslam.patch_size
view_chain:
  registration:
    seqslam: {patch_size: 1}
