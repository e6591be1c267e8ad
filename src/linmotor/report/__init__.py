"""Reports: metrics records, figures in the papers' style, the HTML report."""
