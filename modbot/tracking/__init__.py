"""Measuring where a real robot went: fiducial markers, the floor board, camera tracking.

`markers` owns the marker definitions (the bench twin draws the same ones); OpenCV is an
optional extra (`camera`) and is imported only where a frame is made or read.
"""
