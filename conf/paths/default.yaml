# Where things are read and written.  Relative paths are relative to the working directory.
root_dir: ${oc.env:AXIONML_ROOT,.}
data_dir: ${oc.env:AXIONML_DATA_DIR,${paths.root_dir}/data}
output_dir: ${paths.root_dir}/outputs
figures_dir: ${paths.output_dir}/figures
# AxionLimits-format bound files; null = ../shared/axionlimits/fa when it exists (warning otherwise).
limits_dir: null
