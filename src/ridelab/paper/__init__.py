"""The reproduction of the seed paper: its published numbers, tables, figures and report.

This layer imports the public library; nothing in the library imports it.
"""

from .reference import PaperValue, paper_numbers, reference_data, table4

__all__ = ["PaperValue", "paper_numbers", "reference_data", "table4"]
