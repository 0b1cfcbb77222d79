"""Report stage: pictures and the self-contained HTML pre-fabrication report."""

from sponge_fab.report.html import Check, ReportData, render_report

__all__ = ["Check", "ReportData", "render_report"]
