"""The validation report: views of results files (``context``, ``params``) and Jinja2 templates.

Built by :func:`fwav_ident.pipeline.report.build_report`; nothing here computes a physical result.
"""
