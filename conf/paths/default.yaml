# Where things are read and written.  Relative paths are relative to the working directory.
root_dir: ${oc.env:AXIONML_ROOT,.}
data_dir: ${oc.env:AXIONML_DATA_DIR,${paths.root_dir}/data}
output_dir: ${paths.root_dir}/outputs
figures_dir: ${paths.output_dir}/figures
# Folder of AxionLimits-format bound files (e.g. a checkout of limit_data/fa); null = the copies shipped
# with axionml (axionml/physics/axionlimits/fa).
limits_dir: null
