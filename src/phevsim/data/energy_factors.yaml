# Well-to-wheel factors per unit of fuel energy (or of AC grid energy), docs/spec.md, 13. Metrics.
# petroleum_wh_per_wh: petroleum energy used upstream and on board per Wh delivered;
# ghg_g_per_kwh: greenhouse gases (CO2 equivalent) per kWh delivered.
ecocar_reference:     # defaults of the reference study's era
  description: EcoCAR (reference study era) well-to-wheel factors
  e85: {petroleum_wh_per_wh: 0.314, ghg_g_per_kwh: 248.0}
  grid: {petroleum_wh_per_wh: 0.039, ghg_g_per_kwh: 679.0}
  gasoline: {petroleum_wh_per_wh: 0.985, ghg_g_per_kwh: 331.0}
ecocar_later:         # a later EcoCAR edition
  description: later EcoCAR edition well-to-wheel factors
  e85: {petroleum_wh_per_wh: 0.274, ghg_g_per_kwh: 244.0}
  grid: {petroleum_wh_per_wh: 0.033, ghg_g_per_kwh: 489.0}
  gasoline: {petroleum_wh_per_wh: 0.985, ghg_g_per_kwh: 331.0}
