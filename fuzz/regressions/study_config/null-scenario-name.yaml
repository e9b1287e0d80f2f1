scenarios:
  null: {}
