"""The run engine: what a run is (``spec``), how it is done (``runs``), where its results live
(``store``), how a grid of runs is spread over processes or a Dask cluster (``runner``,
``interrupts``) and the initialisations a run starts from (``inits``). It knows no study."""
