"""The sample experiments' time series (data only; see :mod:`hlddc_opt.samples`)."""
