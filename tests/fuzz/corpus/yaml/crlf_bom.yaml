---
image: 'img.pgm'
resolution: 1e-2
origin: [ 0 , 0 , 0 ]
free_thresh: 0.25
...
