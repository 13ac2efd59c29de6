"""The cloud service's /docs page works without the internet: every asset it loads is the service's own."""
from __future__ import annotations

import re
from urllib.parse import urlparse

import httpx
import pytest

from host.cloud.service.devserver import ServiceProcess
from ui_fixtures import launch_chromium, sync_playwright


@pytest.fixture(scope="module")
def service():
    with ServiceProcess("--map", "room") as s:
        yield s


def test_the_docs_page_names_only_the_services_own_assets(service):
    page = httpx.get(service.url + "/docs", timeout=10)
    assert page.status_code == 200
    assets = re.findall(r"""(?:src|href)=["']([^"']+)["']""", page.text)
    assert assets, "the page loads no script or style"
    for asset in assets:
        assert urlparse(asset).netloc == "", f"/docs loads {asset} from elsewhere"
        assert httpx.get(service.url + asset, timeout=10).status_code == 200, asset


def test_the_docs_page_renders_with_every_outside_request_refused(service):
    outside = []

    def only_local(route):
        host = urlparse(route.request.url).hostname
        if host in ("127.0.0.1", "localhost"):
            return route.continue_()
        outside.append(route.request.url)
        return route.abort()

    with sync_playwright() as playwright:
        browser = launch_chromium(playwright)
        try:
            page = browser.new_page()
            page.route("**/*", only_local)
            page.goto(service.url + "/docs")
            page.wait_for_selector(".swagger-ui .info .title", timeout=15000)
            assert "kiwi cloud" in page.inner_text(".swagger-ui .info .title")
            assert page.locator(".opblock").count() > 0  # the routes are listed
        finally:
            browser.close()
    assert outside == []
