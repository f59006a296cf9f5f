"""terrain_follow's transport security and retry policy against real tf-server processes: TLS,
mTLS and tokens; the retry table shared with the C++ client (tests/client/retry_cases.txt)."""

from __future__ import annotations

import http.client
import json
import ssl
import tempfile
import unittest
from pathlib import Path
from typing import Optional, Tuple

import grpc

from terrain_follow import TerrainClient, TerrainError, advise_retry, retry_pushback, tls_credentials
from tfserver import SOURCE_DIR, TfServer, free_port, make_test_certs

ALICE = "alice-token-0123456789"
QUENTIN = "quentin-token-0123456789"


class RetryTableTest(unittest.TestCase):
    def test_every_shared_case_is_decided_as_it_says(self) -> None:
        cases = 0
        for line in (SOURCE_DIR / "tests" / "client" / "retry_cases.txt").read_text().splitlines():
            if not line.strip() or line.startswith("#"):
                continue
            name, pushback, decision = line.split()
            code = grpc.StatusCode[name]
            wait = None if pushback == "-" else int(pushback) / 1000.0
            retry, least = advise_retry(code, wait)
            self.assertEqual(retry, decision == "retry", line)
            if retry and wait is not None:
                self.assertEqual(least, wait, line)
            cases += 1
        self.assertGreaterEqual(cases, 17)

    def test_the_pushback_trailer_is_read_and_a_malformed_one_ignored(self) -> None:
        self.assertEqual(retry_pushback([("grpc-retry-pushback-ms", "250")]), 0.25)
        self.assertIsNone(retry_pushback([("grpc-retry-pushback-ms", "-1")]))
        self.assertIsNone(retry_pushback([("other", "5")]))
        self.assertIsNone(retry_pushback(None))


class SecureServerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        cls.dir = tempfile.TemporaryDirectory()
        cls.certs = make_test_certs(Path(cls.dir.name))
        tokens = Path(cls.dir.name) / "tokens"
        tokens.write_text(f"alice {ALICE}\nquentin {QUENTIN} query\n")
        cls.good = tls_credentials(cls.certs / "ca.crt", cls.certs / "client.crt",
                                   cls.certs / "client.key")
        cls.http_port = free_port()
        cls.server = TfServer(
            ["--tls-cert", str(cls.certs / "server.crt"), "--tls-key", str(cls.certs / "server.key"),
             "--tls-client-ca", str(cls.certs / "ca.crt"), "--tokens", str(tokens),
             "--http-listen", f"127.0.0.1:{cls.http_port}"],
            client_options={"credentials": cls.good}).start()

    @classmethod
    def tearDownClass(cls) -> None:
        cls.server.close()
        cls.dir.cleanup()

    def client(self, **kwargs) -> TerrainClient:
        kwargs.setdefault("credentials", self.good)
        return TerrainClient(self.server.address, timeout=5.0, **kwargs)

    def test_the_http_api_takes_the_same_mtls_and_tokens(self) -> None:
        context = ssl.create_default_context(cafile=str(self.certs / "ca.crt"))
        context.load_cert_chain(str(self.certs / "client.crt"), str(self.certs / "client.key"))
        path = "/v1/default?locations=44.1,-72.9"
        # By address: a fresh machine may not resolve "localhost"; the certificate names both.

        def get(token: Optional[str]) -> Tuple[int, dict]:
            connection = http.client.HTTPSConnection("127.0.0.1", self.http_port,
                                                     context=context, timeout=5)
            headers = {"Authorization": f"Bearer {token}"} if token else {}
            connection.request("GET", path, headers=headers)
            response = connection.getresponse()
            body = json.loads(response.read())
            connection.close()
            return response.status, body

        status, body = get(QUENTIN)
        self.assertEqual(status, 200, body)
        self.assertEqual(body["status"], "OK")
        with self.client(token=QUENTIN) as client:
            [expected] = client.query_heights([(-72.9, 44.1)], frame="EPSG:4326")
        self.assertEqual(body["results"][0]["elevation"], expected.height)
        status, body = get(None)
        self.assertEqual(status, 401)
        self.assertIn("token", body["error"])
        # Without a client certificate the TLS handshake itself fails.
        bare = ssl.create_default_context(cafile=str(self.certs / "ca.crt"))
        connection = http.client.HTTPSConnection("127.0.0.1", self.http_port, context=bare,
                                                 timeout=5)
        with self.assertRaises((ssl.SSLError, ConnectionError, OSError)):
            connection.request("GET", path)
            connection.getresponse().read()
        connection.close()

    def test_mtls_with_a_token_answers(self) -> None:
        with self.client(token=ALICE) as client:
            self.assertGreater(client.info().triangle_count, 0)
            with client.follower() as follower:
                follower.send([(1, 670000.0, 4885000.0)])
                results = list(follower.results())
            self.assertEqual(len(results), 1)

    def test_no_token_is_unauthenticated_and_a_missing_scope_permission_denied(self) -> None:
        with self.client() as client:
            with self.assertRaises(TerrainError) as caught:
                client.info()
            self.assertEqual(caught.exception.code, grpc.StatusCode.UNAUTHENTICATED)
        with self.client(token=QUENTIN) as client:
            client.query_heights([(670000.0, 4885000.0)])
            with self.assertRaises(TerrainError) as caught:
                with client.follower() as follower:
                    follower.send([(1, 670000.0, 4885000.0)])
                    list(follower.results())
            self.assertEqual(caught.exception.code, grpc.StatusCode.PERMISSION_DENIED)
            self.assertIn("'follow' scope", caught.exception.message)

    def test_a_certificate_of_another_ca_or_none_is_refused(self) -> None:
        for credentials in (tls_credentials(self.certs / "ca.crt"),
                            tls_credentials(self.certs / "ca.crt", self.certs / "stranger.crt",
                                            self.certs / "stranger.key")):
            with self.client(credentials=credentials, token=ALICE) as client:
                with self.assertRaises(TerrainError) as caught:
                    client.info()
                self.assertEqual(caught.exception.code, grpc.StatusCode.UNAVAILABLE)

    def test_plaintext_is_refused(self) -> None:
        with TerrainClient(self.server.address, timeout=2.0, token=ALICE) as client:
            with self.assertRaises(TerrainError) as caught:
                client.info()
            self.assertEqual(caught.exception.code, grpc.StatusCode.UNAVAILABLE)


class TokenSafetyTest(unittest.TestCase):
    def test_a_token_is_not_sent_in_plaintext_beyond_loopback(self) -> None:
        with self.assertRaises(ValueError):
            TerrainClient("10.1.2.3:50051", token=ALICE)
        TerrainClient("127.0.0.1:50051", token=ALICE).close()
        TerrainClient("10.1.2.3:50051", token=ALICE, insecure=True).close()

    def test_a_certificate_needs_its_key(self) -> None:
        with self.assertRaises(ValueError):
            tls_credentials(None, "client.crt", None)


if __name__ == "__main__":
    unittest.main()
