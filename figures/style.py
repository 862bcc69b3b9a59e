"""The one look every figure shares; import it before pyplot is used anywhere."""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # figures are made without a display, in the pipeline and in tests
import matplotlib.pyplot as plt  # noqa: E402

SINGLE_COLUMN = 3.4  # [in] width of one column of the paper
DOUBLE_COLUMN = 7.0  # [in]
PNG_DPI = 200

plt.rcParams.update(
    {
        "font.family": "sans-serif",
        "font.sans-serif": ["DejaVu Sans"],
        "mathtext.fontset": "dejavusans",
        "font.size": 8,
        "axes.labelsize": 8,
        "axes.titlesize": 8,
        "legend.fontsize": 7,
        "xtick.labelsize": 7,
        "ytick.labelsize": 7,
        "axes.linewidth": 0.6,
        "lines.linewidth": 1.2,
        "lines.markersize": 4,
        "xtick.direction": "in",
        "ytick.direction": "in",
        "xtick.top": True,
        "ytick.right": True,
        "legend.frameon": False,
        "savefig.bbox": "tight",
        "savefig.pad_inches": 0.02,
        # TrueType instead of Type 3 fonts: journals reject Type 3 in submitted PDFs.
        "pdf.fonttype": 42,
        "ps.fonttype": 42,
    }
)

_CASE_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"]


def case_color(case):
    """Same colour for a case in every figure."""
    return _CASE_COLORS[(int(case) - 1) % len(_CASE_COLORS)]


def figure(width=SINGLE_COLUMN, aspect=0.75, **kwargs):
    return plt.subplots(figsize=(width, width * aspect), **kwargs)


def save(fig, path):
    """Writes the vector PDF at `path` and a PNG preview beside it; returns both paths."""
    pdf = Path(path)
    png = pdf.with_suffix(".png")
    pdf.parent.mkdir(parents=True, exist_ok=True)
    # No creation date, so a rerun with the same data gives the same bytes.
    fig.savefig(pdf, metadata={"CreationDate": None})
    fig.savefig(png, dpi=PNG_DPI)
    plt.close(fig)
    return pdf, png


def write(fig, table, out_pdf, out_csv=None):
    """Save a figure (PDF + PNG) and the table it plots (CSV beside the PDF by default)."""
    pdf, png = save(fig, out_pdf)
    csv = Path(out_csv) if out_csv else pdf.with_suffix(".csv")
    table.to_csv(csv, index=False)
    return pdf, png, csv
