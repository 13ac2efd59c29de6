"""The roadmap study: kind x size x map x seed on Dask; its random maps and optimum; precompute, bytes, quality, repairs."""
