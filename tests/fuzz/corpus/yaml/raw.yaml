image: img.pgm
mode: raw
resolution: 0.02
origin: [1.5, 2, 0.3]
