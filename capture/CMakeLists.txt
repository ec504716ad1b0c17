# capture/: capture-and-calibration studio. Target: realbrush_capture, rb-capture.
