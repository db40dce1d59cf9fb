board: {type: charuco, squares: [12, 9], square_size: 0.06, marker_size: 0.045, dictionary: DICT_5X5_100}
