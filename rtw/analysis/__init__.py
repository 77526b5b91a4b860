"""Reading results: :mod:`rtw.analysis.results` (run folders as tables, confidence intervals),
:mod:`rtw.analysis.calibration` (the off-road task's targets) and :mod:`rtw.analysis.teacher_signal`
(the teacher's power analysis). Nothing here loads torch."""
