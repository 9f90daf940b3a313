"""Reports: report.json, profile CSV files, plots and report.html."""
