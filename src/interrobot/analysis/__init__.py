"""The analysis of finished runs: metrics, cells over seeds (``groups``), tables, figures,
claims, the experiment registry (``experiment``) and the report. It knows no study."""
