image: img.png
resolution: 0.05
mode: scale
negate: yes
origin: [0.0, 0.0, 3.14]
occupied_thresh: 1
free_thresh: 0
