this is not netcdf
