image: "img.pgm"
mode: scale
resolution: 0.1 # m
origin: [0, 0, 0]
negate: 1
occupied_thresh: 0.65
free_thresh: 0.25
