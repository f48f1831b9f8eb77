# expect: 'sync': must be one of 'exact' 'approximate'
sync: nearest
