# room_nav2_trap.yaml - img.pgm with the nav2 free_thresh 0.25, which
# turns the grey 205 (unknown) cells into free ones
image: img.pgm
resolution: 0.05
origin: [0.0, 0.0, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.25
mode: trinary
