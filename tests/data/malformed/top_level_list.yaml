# expect: 2 -: the top level must be a mapping
- format: syncguard/1
- name: t
