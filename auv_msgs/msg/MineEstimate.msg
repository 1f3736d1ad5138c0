# Localized mine in map_ned (x north, y east).
uint32 id
float64 x_m
float64 y_m
float64[4] covariance_m2   # 2x2 position covariance, row-major [xx, xy, yx, yy] [m^2]
uint32 detection_count     # detections associated with this mine (the thesis' count)
