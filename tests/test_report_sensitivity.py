"""The report's sensitivity partial shows each swept range as ``value: ours`` pairs."""

from __future__ import annotations

import jinja2


def test_swept_values_render_as_text_not_a_dict_method():
    """A row key ``values`` rendered Jinja's attribute lookup first: ``dict.values``, printed as
    ``<built-in method values of dict object at 0x...>`` (found by the two-clean-runs check, whose
    address differed between runs). The key is ``sweep``."""
    env = jinja2.Environment(loader=jinja2.PackageLoader("fwav_ident.report", "templates"),
                             autoescape=True)
    row = {"item": 11, "quantity": "wing C max net lift", "unit": "N", "parameter": "battery_k_m",
           "fixed": False, "baseline": "0.7205", "sweep": "0.5: 0.81, 1: 0.72", "paper": "0.15"}
    html = env.get_template("_sensitivity.html.j2").render(
        sensitivity={"produced": True, "flagged": [], "ranges": [row], "figures": [],
                     "source": "results/validation/published_sensitivity.csv"})
    assert "<td>0.5: 0.81, 1: 0.72</td>" in html
    assert "built-in method" not in html
