board:
  type: chessboard
  inner_corners: [1000000, 1000000]
  square_size: 1e-300
  sqare_size: 0.03
