%YAML:1.04799999ecnits: !!opencv-matrix
   rows: 5
   cols: 1
tav-matrix
   rows: 5
   cols: 1
tacametml ver