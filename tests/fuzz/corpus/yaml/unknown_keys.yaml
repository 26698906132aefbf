image: img.pgm
resolution: 0.05
origin: [0, 0, 0]
extra:
  nested: [1, 2]
  - item
"quoted key": 1
