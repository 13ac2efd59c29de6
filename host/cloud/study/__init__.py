"""The roadmap study: kind x size x map x seed on Dask; precompute, bytes, query time, quality, repairs."""
