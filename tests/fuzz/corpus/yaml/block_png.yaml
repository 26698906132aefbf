image: img.png
resolution: 0.05
origin:
  - 1.0
  - -2
  - 0
negate: "no"
mode: trinary
