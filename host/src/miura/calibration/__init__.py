"""Model calibration from measured tips: the parameters, the samples, the fit, the calibrated design."""
